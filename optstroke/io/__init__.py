"""Input and output: problem files, atomic result folders, figures and animations."""
