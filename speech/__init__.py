"""Hearing and speaking: audio sources, endpointing, yes/no recognition, TTS.

The dialogue machines know only the :class:`dialogue.answers.Speaker` and
:class:`dialogue.answers.Listener` protocols; this package implements them
(``TtsSpeaker``, ``ReplayListener``, ``MicrophoneListener``) and imports
nothing else of ``dialogue``.
"""
