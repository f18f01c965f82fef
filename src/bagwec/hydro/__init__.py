"""hydro."""
