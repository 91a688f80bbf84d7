"""Reference PyTorch modules of the models hdc-eval runs (HDCNet/TDCNet, DFNet), their configs,
and the HDF5 weights format v1 writer/reader."""
from .config import ConfigError, DFNetConfig, HDCNetConfig
from .dfnet import DFNet
from .hdcnet import HDCNet, apply_batchnorm_eps, batchnorm_eps

__all__ = ["ConfigError", "DFNetConfig", "HDCNetConfig", "DFNet", "HDCNet", "apply_batchnorm_eps", "batchnorm_eps"]
