format: jb-book
root: intro
parts:
  - caption: The result
    chapters:
      - file: report
  - caption: The model
    chapters:
      - file: model
      - file: fig02_mesh_force
  - caption: The smoothing functions (Sect. 2-3 of the paper)
    chapters:
      - file: fig03_unit_steps
      - file: fig04_model3_order
      - file: fig05_model3_eps2
      - file: fig06_model_comparison
  - caption: Harmonic balance (Sect. 3.2 and 4.2 of the paper)
    chapters:
      - file: hbm_method
      - file: fig07_hbm_models
      - file: fig13_eps2_effect
  - caption: Numerical simulation against harmonic balance (Sect. 4.1)
    chapters:
      - file: ns_method
      - file: fig08_hbm_vs_ns
      - file: fig09_time_histories
      - file: fig10_mesh_force
      - file: fig11_spectra_delta2
      - file: fig12_spectra_force
  - caption: The feasibility study (Tables 3-4, Fig. 14)
    chapters:
      - file: table3_feasibility
      - file: table4_min_eps2
      - file: fig14_eps2_accuracy
      - file: why_hbm_fails
  - caption: Beyond the paper
    chapters:
      - file: exact_reference
      - file: smoothing_convergence
      - file: effect_of_smoothing
      - file: hbm_without_smoothing
      - file: system_files
      - file: rattle_maps
  - caption: API reference
    chapters:
      - file: api_core
      - file: api_solvers
      - file: api_studies
      - file: api_book
  - caption: About this companion
    chapters:
      - file: design
