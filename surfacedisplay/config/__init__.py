"""The one strict reader and validator for every file the project reads.

Protocols, scenes, lab hardware files and calibrations all go through here:

``nodes``
    Safe YAML parsing into position-carrying nodes (PyYAML's safe composer
    only; no tag that builds objects; duplicate keys, merge keys, documents
    too large, too deep or expanding to too many nodes refused).
``spec``
    A small schema language: one definition both validates nodes (each
    error one line with file, line, column and field) and prints JSON Schema.
``errors``
    :class:`~surfacedisplay.config.errors.ConfigError`, the one error form
    (``file:line:col: field.path: message``; exit code 2).
``suggest``
    Did-you-mean suffixes for error messages.
``paths``
    Paths relative to a file that may not leave its project folder.

Importing this package has no side effects.
"""
