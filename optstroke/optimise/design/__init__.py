"""Geometry co-design: the [design] settings, the joint NLP and the co-design driver."""
