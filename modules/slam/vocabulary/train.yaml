# evp-vocab-train settings of the shipped vocabulary (see README.md beside it).
scales: [1.0, 0.7, 0.5, 0.35]
tile_overlap: 0.5
max_tiles_per_image: 150
vocabulary:
  branching: 10
  levels: 4
  seed: 1
