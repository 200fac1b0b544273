"""Above the pipeline: studies that run the whole pipeline many times (never called by it).

* :mod:`subsymbolic.studies.study` -- conditions x seeds, each a whole run directory;
* :mod:`subsymbolic.studies.hypothesis` -- the paper's closing hypothesis as a 2 x 2 study;
* :mod:`subsymbolic.studies.benchmark` -- the method on other Gymnasium environments.
"""
