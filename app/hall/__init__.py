"""A lecture hall: one class URL served by several class servers (shards), on this machine or on a Dask cluster."""
