"""Machinery shared by every formulation: settings, limits, statuses, results, multistart, scaling."""
