"""The technique families, one module or folder each, named as the report's pages and the scene
folders: their scenes, measurements and charts. :mod:`.registry` says which have a
``python -m py_harness chart`` command and runs one."""
