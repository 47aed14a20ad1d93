"""The sandbox side: every file in this folder runs *inside* the sandbox.

These modules are bound read-only into each bubblewrap sandbox (at
``/opt/grader/sandbox``) and imported there as the package ``sandbox``; the
trusted side imports the same files as ``grader.sandbox`` for the wire format
(:mod:`.channel`, :mod:`.protocol`) and nothing else.  So they import only the
standard library and NumPy, and never the rest of ``grader``.

``channel``   the data-only wire format: framing and encoding, every size capped
``protocol``  the typed messages that cross the channel, the reply errors, the
              exception names, the worker's configuration
``confine``   what the worker does to itself before student code runs (limits,
              privileges)
``spy``       the in-sandbox inverse spy (reporting only)
``worker``    imports the student's package and answers calls, one handler per message
``zygote``    a warm sandbox that forks one isolated worker per submission (batch jobs)

Nothing here decides a score: the trusted side (the rest of ``grader``)
treats every byte that comes out of here as hostile.
"""
