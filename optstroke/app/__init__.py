"""The services behind the commands: evaluate, solve, frontier and sweep, and what they write."""
