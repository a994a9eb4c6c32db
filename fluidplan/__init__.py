"""fluidplan: batch path planning for mobile robots with the fluid model.

Li & Bui, "Robot Path Planning Using Fluid Model", J. Intelligent and Robotic
Systems 21:29-50, 1998.
"""

__version__ = "0.1.0"
