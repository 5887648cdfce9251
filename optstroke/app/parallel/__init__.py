"""Process plumbing: forked children and local worker pools."""
