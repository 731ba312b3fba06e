"""The model as pure NumPy: no files, no printing, no plots.

``geometry`` (``Dist``, Eq. 5, and the swept clearance of a step),
``candidates`` (the velocity set V), ``objective`` (the terms of Eq. 2-5 as
columns of one matrix, their sum Eq. 1, and the ``Scene`` of one episode),
``policy`` (Eq. 7 and the eligibility Eq. 14-15), ``reward`` (Sect. 4.1),
``episode`` (one rollout) and ``records`` (episodes as arrays).
"""
