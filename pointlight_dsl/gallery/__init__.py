"""The gallery: a library as a static site to browse (pldc gallery).

collect.py renders every display and design condition (svg figure, html
player) in memory; pages.py writes the index and the design pages; cli.py is
the command, which writes the whole site at once.
"""
