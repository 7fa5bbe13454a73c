"""Evaluation at scale: taught actions tried on many randomized tables (``iropro eval``).

``tables`` makes each run's table from its seed (pure), ``outcomes`` says how a run ended
(pure), ``report`` sums runs up (pure maths, then matplotlib pictures and HTML),
``runner`` carries one run out in a Workcell, ``engine`` spreads runs over Ray actors
(one Workcell per worker, built once). Importing this package imports neither Drake
nor Ray.
"""
