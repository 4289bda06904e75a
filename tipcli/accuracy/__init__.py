"""What accuracy costs: the work-precision study and runs that ask for an accuracy (``ladder``)."""
