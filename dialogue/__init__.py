"""Spoken fault dialogues: state-machine configs, TTS and yes/no recognition.

Talks to the architecture only through the message bus: issues arrive on
``dialogue``, resolutions leave on ``<node>/resolution``.
"""
