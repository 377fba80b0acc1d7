"""Face liveness: tell a real face in front of the camera from a photo or a screen replay.

The workflow of the seed thesis (chapter 7): gather face crops from a "real"
and a "fake" video (:mod:`.dataset`), train a texture (:mod:`.texture`) or a
small CNN (:mod:`.net`) classifier saved as one model folder (:mod:`.model`),
add motion cues on each face track (:mod:`.cues`), and run it live
(:mod:`.detector`).
"""
