"""biaxdem workflow library: scenes from the config, tables from the stores, figures.

Data flows one way: config -> scene (:mod:`pipeline.scenarios`) -> solver -> run store ->
tables (:mod:`pipeline.aggregate`, :mod:`pipeline.biaxial`) -> figures
(:mod:`pipeline.figures`). All quantities are SI (m, s, kg, N; a 2D pressure is N/m).
"""
