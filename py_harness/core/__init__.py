"""What every part of the harness shares: where things live (:mod:`.paths`), the renderer client
and its one error type (:mod:`.renderer`), timed renders (:mod:`.timing`), scene files and JSON
pointers (:mod:`.scenes`), image metrics (:mod:`.metrics`), image assertions for tests
(:mod:`.compare`), charts (:mod:`.charts`), image sheets (:mod:`.sheets`) and result files
(:mod:`.results`)."""
