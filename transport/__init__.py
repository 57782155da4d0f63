"""How the parts of a run talk: the message bus (in-process and over Zenoh) and the simulated clock they share.

Knows nothing of task trees, speech, vision or physics; the application
(``hrc``) says which role may publish on which topic.
"""
