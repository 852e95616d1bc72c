"""Force regulation: the strawberry paper's fuzzy P controller and the PPS force summaries it uses."""
