"""Parameter identification from measurements (least squares on the exact model)."""
