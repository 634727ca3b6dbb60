"""The design search of the paper's chain (``slidecert search``): μ0, a boundary layer, coverage."""
