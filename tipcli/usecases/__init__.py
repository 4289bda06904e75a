"""The use cases: every command of tipcli as one function (tipcli.api names them), shared by the
command line and the Python API."""
