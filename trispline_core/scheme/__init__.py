"""The paper (Li & Wang 2001): basis functions, patches, the recursion and its boundary data."""
