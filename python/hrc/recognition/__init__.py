"""Plan recognition front end (ch. 3): trajectory types, target objects, the per-frame pipeline."""
