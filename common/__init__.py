"""The bottom layer of the testbed: what every package shares and nothing of the project's own.

* :mod:`common.errors`: the one root of the errors a user can cause or meet (``TestbedError``).
* :mod:`common.blas`: one BLAS thread by default.
* :mod:`common.atomic`: files written whole or not at all; output paths checked before any work.
* :mod:`common.keyvalue`: the ``KEY=VALUE`` parser of ``--set`` and ``--stream``.
* :mod:`common.jsonable`: the one conversion of results and configurations into JSON types.

It imports no other package of the testbed (the import contract in ``tests/test_layers.py`` holds it).
"""
