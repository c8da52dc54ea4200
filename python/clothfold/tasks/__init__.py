"""The two folding tasks: the towel momentum fold and the shirt sleeve fold."""

__all__: list[str] = []
