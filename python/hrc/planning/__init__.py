"""Task models learned from demonstrations and the separation planner (ch. 6)."""
