"""``tamgen author``: make a pack live, on your own model, in the browser.

An application on top of the core, the previewer and the exports: a local
HTTP server (:mod:`tamgen.author.server`, the standard library's) holding one
warm generator (:mod:`tamgen.author.session`), and a page
(``assets/author.html``) with every generator parameter as a control
(:mod:`tamgen.author.controls`) that draws the pack on a model with the web
export's own WebGL2 viewer.
"""
