"""Tables, claims, readings and figures: what the results say, computed once and written beside the tables."""
