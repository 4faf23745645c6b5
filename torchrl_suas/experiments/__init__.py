"""Multi-run experiments: the restartable stages of ``reproduce`` and ``ablate`` (:mod:`.pipeline`,
:mod:`.reproduction`) and the report they write (:mod:`.report`)."""
