"""The grasping skill shared by the stages that reach and grasp: the workbench (find the object,
open-loop reach, reflex grasp, scoring), the visual servo, and their parameters."""
