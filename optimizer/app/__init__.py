"""The application layer: the ``dynmanip`` command line, the ``view`` command and the service.

It is the only part of the package that imports :mod:`problems` (the ready robots).
"""
