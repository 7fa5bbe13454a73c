"""The station's camera seen through perception: the layer above both.

``scene`` renders a station scene into the frame perception reads (with the sensor's
errors when asked), gives the scene's ground truth, and configures a ``Perception`` for
the station's camera; ``cli`` is the ``iropro perceive`` command. Neither the station
nor perception imports this package, so each stays usable without the other.
"""
