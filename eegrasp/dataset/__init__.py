"""Grasp datasets: hands × objects searched as content-addressed jobs, Parquet shards, a manifest.

`build_dataset(DatasetInputs, DatasetSettings, engine)` runs the jobs that are not finished yet;
`read_dataset(outdir)` loads the rows as a pyarrow table; `dataset_status(outdir)` summarises a
dataset. See docs/dataset.md.
"""

from eegrasp.dataset.jobs import DatasetSettings, Job
from eegrasp.dataset.run import DatasetInputs, RunReport, build_dataset
from eegrasp.dataset.shards import read_dataset
from eegrasp.dataset.status import dataset_status

__all__ = ["DatasetInputs", "DatasetSettings", "Job", "RunReport", "build_dataset", "dataset_status",
           "read_dataset"]
