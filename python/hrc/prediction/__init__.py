"""Human motion prediction: short-term (ch. 4) and long-term (ch. 5)."""
