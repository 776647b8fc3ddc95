# reports/: tables, plots and HTML from metrics' results. Its first tables
# arrive with `gist bench`; nothing is built here yet.
