"""Mission bookkeeping leaves: which fruit is next, which were given up on, and why."""
