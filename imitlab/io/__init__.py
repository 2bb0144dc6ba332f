"""Readers and writers of motion files: Kondo RCB-3 (:mod:`imitlab.io.rcb`) and human motion
capture, ASF/AMC and BVH (:mod:`imitlab.io.mocap`)."""
