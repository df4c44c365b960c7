"""What every benchmark front end shares: episode records, metrics, the results store."""
