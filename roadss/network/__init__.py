"""From drives to a road network: GPS positions, map matching, linear referencing and segments.

The layer between the estimators and the workflows: a drive's positions (GPS fused with the speed),
the roads it ran on (a hidden Markov map matcher over the user's network), and the chainage of every
sample along its road, so that the estimated profiles of many drives can be placed on the same
segments. Needs the ``network`` extra (shapely, pyproj, pyogrio, geopandas).
"""
