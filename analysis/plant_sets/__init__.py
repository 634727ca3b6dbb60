"""Sets of true plants: sound enclosures of their discrete coefficients (the seam for new
uncertainty descriptions)."""
