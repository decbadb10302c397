"""Beyond the paper: the global method (energy over the C¹ space), its direct and iterative solvers."""
