"""Readers and writers of motion files: Kondo RCB-3 (:mod:`imitlab.io.rcb`)."""
