from kinemath._core import *
