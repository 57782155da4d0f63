"""Spoken fault dialogues: state-machine configs and the machines they build.

Hearing and speaking live in ``speech``; the dialogue sees them only through
the ``Speaker`` and ``Listener`` protocols of ``dialogue.answers``.

Talks to the architecture only through the message bus: issues arrive on
``dialogue``, resolutions leave on ``<node>/resolution``.
"""
