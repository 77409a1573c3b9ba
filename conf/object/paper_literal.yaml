# Table 1's literal k_e = 50 N/m. The 5 N squeeze would need 0.1 m of compression, the whole
# object length (MODEL §3): this preset is kept to show that, and it fails validation.
name: paper_literal
k_e: 50.0  # [N/m]
