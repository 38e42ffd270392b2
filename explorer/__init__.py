"""Mine Explorer: the headless core.

A simulated drone explores confined spaces with a 360 degree time-of-flight camera, a 3D occupancy map,
a semantic network of regions and a clingo reasoner (Akbari et al., "Intelligent Exploration and
Autonomous Navigation in Confined Spaces"). Nothing in this package imports the server or the web.
"""

__version__ = "0.1.0"
