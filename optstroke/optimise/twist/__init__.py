"""Twist objectives of swimmers that translate and rotate: objectives, reachable span, least power for a twist."""
