# Benchmarks live behind `shields bench`; the side-by-side LAMMPS comparison is bench/lammps/.
