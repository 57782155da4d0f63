"""Hierarchical task trees (THEN / AND / OR goal nodes, behaviour leaves),
activation spreading and the fault interface.

Knows nothing of speech, vision or physics: worlds plug in through
:class:`architecture.behavior.Behavior`, everything else talks through the
message bus in :mod:`transport.bus`.
"""
