"""Running experiments: configs (:mod:`.config`), run folders (:mod:`.run_folder`), the start and end
of a run (:mod:`.session`) and restartable, fingerprinted stages (:mod:`.stages`)."""
