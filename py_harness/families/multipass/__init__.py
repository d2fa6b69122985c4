"""Multipass rendering and blending: the scenes and their NumPy expectations (:mod:`.scenes`),
and ``chart multipass`` (:mod:`.chart`)."""
