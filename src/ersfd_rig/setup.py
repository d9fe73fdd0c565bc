"""Build script of the ersfd_rig ament_python package (colcon / ROS 2 conventions)."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'ersfd_rig'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'tests']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', sorted(glob('config/*.yaml') + glob('config/*.xml'))),
        ('share/' + PACKAGE + '/launch', sorted(glob('launch/*.py'))),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ersfd-rig maintainers',
    maintainer_email='ersfd-rig@example.com',
    description='Virtual test rig for a rotor on an elastic ring squeeze film damper (ERSFD)',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'ersfd-rig = ersfd_rig.cli:entry_point',
            'simulator = ersfd_rig.nodes.simulator:main',
            'ramp_controller = ersfd_rig.nodes.ramp_controller:main',
            'analysis = ersfd_rig.nodes.analysis:main',
            'recorder = ersfd_rig.nodes.recorder:main',
            'foxglove_bridge = ersfd_rig.nodes.foxglove_bridge:main',
        ],
    },
)
