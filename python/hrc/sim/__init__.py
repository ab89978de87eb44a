"""The simulated work cell: simulated humans, perception noise, scenarios."""
