"""The empirical four-variable model of the granular clock (paper, section 3)."""
