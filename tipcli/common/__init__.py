"""The shared leaves: units, CSV tables, the error types, file names, outline tables, BLAS
thread pools and how a plugin's failure is reported. They import nothing of tipcli above them."""
