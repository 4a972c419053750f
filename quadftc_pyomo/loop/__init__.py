"""The closed loop of Fig. 1: controller, plant and sensors stepped together; log, outcome."""
