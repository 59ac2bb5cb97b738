"""What a run is judged and studied by: metrics, figures, faults, margins, sweeps."""
