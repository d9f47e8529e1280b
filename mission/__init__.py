"""circumnav: bearing-only distributed circumnavigation for asymmetric Dubins UAVs."""

__version__ = "0.1.0"
