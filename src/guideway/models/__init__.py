"""Models: vehicles, suspensions, guideways, profiles, spectra.

Importing the package registers the magnet topologies ``"EMS"`` and ``"EDS"``
(:mod:`guideway.models.magnet_topologies`) beside the built-in Models I-IV, so every
process that uses guideway (also a sweep's spawned workers) knows them.
"""

import guideway.models.magnet_topologies  # noqa: F401  (registers EMS and EDS)
