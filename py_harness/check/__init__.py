"""Golden-image checks for other projects' CI: render scenes and compare each image with a
committed reference (``python -m py_harness check``), or compare an image inside a pytest test
(the ``assert_matches_reference`` fixture of :mod:`.pytest_plugin`). Tolerances per metric,
adapter and scene are in :mod:`.tolerance`; the comparison and its evidence (JUnit, HTML) in
:mod:`.golden`."""
