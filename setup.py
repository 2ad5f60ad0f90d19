from glob import glob

from setuptools import find_packages, setup

package_name = 'usv_planner'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(include=['usv_planner*', 'usv_sim*', 'usv_interfaces_py*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='usv_planner developers',
    description='ACO/ACOLS/PSO path planning for USVs, with a CyberShip II simulator',
    license='Apache-2.0',
    python_requires='>=3.11',
    entry_points={
        'console_scripts': [
            'usv_bench = usv_planner.bench:main',
        ],
    },
)
