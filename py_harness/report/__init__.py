"""The report: the lecture as a static HTML site. :mod:`.page` is what a page is and writes to,
:mod:`.site` builds the site from the pages of :mod:`.pages` (one module per page),
:mod:`.showcase` is the gallery of every scene."""
