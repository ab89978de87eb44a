"""Robot and human models, safety controllers and monitors (ch. 1, §4.4.6)."""
