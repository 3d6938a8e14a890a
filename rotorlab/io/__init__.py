"""rotorlab.io"""
