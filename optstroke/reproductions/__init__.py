"""The reproductions of results/: the registry and one module per results folder."""
