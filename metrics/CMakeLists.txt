# metrics/: scoring of gist_core outputs against ground truth. Its first
# measures arrive with the capture and mapping work; nothing is built here yet.
