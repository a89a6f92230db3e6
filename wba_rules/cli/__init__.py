"""The ``wba`` command line: a thin layer over the library."""
