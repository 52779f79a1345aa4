# The MapTR baseline: the DTCLMapper-b network with every DTCLMapper module
# off (no VPPSM: learned instance / point queries and reference points; no
# one-to-many queries; no contrastive head).
_base_: [model_dtcl_b.yaml]
model:
  contrastive_dims: 0
  vppsm:
    enabled: false
  hybrid:
    num_queries: 0
